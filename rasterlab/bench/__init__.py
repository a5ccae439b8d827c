"""The benchmarks (docs/performance.md, docs/startup.md): render timings (:mod:`.renders`),
the multi-view table (:mod:`.views`) and a fresh process's start-up (:mod:`.startup`)."""
