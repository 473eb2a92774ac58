"""Neural network modules of Social-WaGDAT."""
