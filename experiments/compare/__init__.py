"""Gating a change: two versions of a stack compared on the same runs, with a yes or no at a
stated confidence (``parksuite compare``)."""
