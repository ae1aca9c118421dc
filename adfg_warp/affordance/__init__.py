"""affordance stage of adfg-warp."""
