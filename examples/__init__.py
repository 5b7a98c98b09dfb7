"""Example plugins, installed with the suite as ``parksuite.examples``: load one by module path
(``parksuite.examples.stanley:Stanley``) or by file (``examples/stanley.py:Stanley``)."""
