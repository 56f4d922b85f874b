"""Tables, verdicts and plots from a run."""
