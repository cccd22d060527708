// Replaced by the ui sources.
