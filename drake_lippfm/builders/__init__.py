"""builders layer of drake_lippfm."""
