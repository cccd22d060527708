// Replaced by the plot sources.
