"""hands stage of adfg-warp."""
