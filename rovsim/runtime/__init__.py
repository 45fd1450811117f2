"""Running replicates: executors (serial, process pool, Dask), the resumable results store, progress bars."""
