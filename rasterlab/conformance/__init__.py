"""The CPU-vs-GPU conformance suite (docs/conformance.md): the cases, one module per family
(:mod:`.cases`), the runner that draws each case on both backends and compares them
(:mod:`.runner`); the report is :mod:`rasterlab.diff.report`."""
