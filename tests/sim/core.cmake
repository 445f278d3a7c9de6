# core simulator tests
