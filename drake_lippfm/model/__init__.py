"""model layer of drake_lippfm."""
