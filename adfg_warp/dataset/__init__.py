"""dataset stage of adfg-warp."""
