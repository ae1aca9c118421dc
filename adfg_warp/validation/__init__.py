"""validation stage of adfg-warp."""
