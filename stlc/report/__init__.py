"""Reports: rich tables and plot files, the edge where results meet the user."""
