"""The course's conventions (docs/contract.md §7, docs/course.md): the labs' prepared
arrays (:mod:`.conventions`), the catalogue of the labs' mistakes (:mod:`.catalogue`) and
the stand-ins of the course's models (:mod:`.standins`)."""
