"""The MuJoCo simulation node standing in for the Rethink Baxter."""
