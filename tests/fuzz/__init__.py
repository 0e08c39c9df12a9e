"""The fuzz corpus (issue 15): seeded mutations of the shipped inputs, run in-process."""
