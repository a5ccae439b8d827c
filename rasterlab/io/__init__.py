"""The files the core reads and writes: OBJ meshes (:mod:`.obj`, its compiled fast path
:mod:`.obj_fast`), MTL materials (:mod:`.mtl`), text decoding (:mod:`.textfile`), the
per-pixel maps a render saves (:mod:`.maps`) and 8-bit RGB pictures (:mod:`.images`)."""
