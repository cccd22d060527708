# Plot tests.
