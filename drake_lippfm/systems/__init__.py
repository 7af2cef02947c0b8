"""systems layer of drake_lippfm."""
