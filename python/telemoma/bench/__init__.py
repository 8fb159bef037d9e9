"""Benchmarks that wire concrete parts together (devices, channel, robots): they live above all
three, so none of those packages needs to import the others. `telemoma bench WHAT` runs them."""
