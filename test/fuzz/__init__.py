"""Property-based fuzzing of every parser (see harness.py and strategies.py)."""
