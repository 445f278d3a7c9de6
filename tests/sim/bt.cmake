# bt simulator tests
