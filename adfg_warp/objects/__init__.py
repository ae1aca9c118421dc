"""objects stage of adfg-warp."""
