# tests for gnss
