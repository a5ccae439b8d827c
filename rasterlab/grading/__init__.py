"""Grading the course's renders (docs/explain.md): the rules a picture is judged by
(:mod:`.judge`), which catalogued picture explains it (:mod:`.verdict`), the student's
file (:mod:`.student`), the variants rendered once per scene (:mod:`.renderer`,
:mod:`.variants`), the explanation (:mod:`.explain`) and its hints (:mod:`.hints`), a
class's grades (:mod:`.grade`), the HTML pages (:mod:`.pages`), Gradescope's results
(:mod:`.gradescope`), the command line (:mod:`.commands`), the confusion table
(:mod:`.confusion`) and the numbers behind a pixel (:mod:`.trace`, :mod:`.trace_text`).
The backends are imported inside the functions that render."""
