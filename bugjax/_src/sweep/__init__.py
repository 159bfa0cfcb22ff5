"""Sweep engine: config, flattening, sharded chunked execution, Parquet storage."""
