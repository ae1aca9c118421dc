"""synthesis stage of adfg-warp."""
