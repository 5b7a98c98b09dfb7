"""Monte Carlo campaigns: a spec's sampled parameter space run on an executor, one record per
run streamed to ``runs.jsonl``, resumed, summarised, replayed.

- :mod:`.spec`: the TOML spec and its checks; :mod:`.params`: parameter names and how they apply;
- :mod:`.samplers`: one class per sampler; :mod:`.records`: the record format and the folder;
- :mod:`.runner`: the worker side; :mod:`.driver`: the parent side (resume, stop rules, batches);
- :mod:`.replay`; :mod:`.summary` (pure statistics) with :mod:`.intervals`; :mod:`.outputs`.
"""

from __future__ import annotations


