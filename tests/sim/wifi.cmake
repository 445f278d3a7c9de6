# wifi simulator tests
