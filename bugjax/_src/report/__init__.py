"""Report: statistics, figures, paper values and report.md from sweep results."""
