# Store tests.
