"""plotting layer of drake_lippfm."""
