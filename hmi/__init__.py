"""The technician's HMI in the browser, the read-only lab view, and the training replay (docs/hmi.md)."""
