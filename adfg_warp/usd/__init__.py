"""usd stage of adfg-warp."""
