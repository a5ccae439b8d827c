"""The independent mutants of issue 25's grader (rasterlab explain / grade): written from
docs/contract.md §9-10 and the code, without reading the tests (names start with
"I-grader-"; tools/mutants_independent.py adds them to INDEPENDENT)."""

from __future__ import annotations

from mutant_kinds import (
    CORPUS_VERDICTS,
    EXPLAIN,
    EXPLAIN_RANKING,
    GRADE,
    HINTS_LUMA,
    TRUST,
    Mutant,
)

#: issue 28: the tests that hold the six mutants the files above let survive
ROUND2 = "tests/unit/test_grader_mutants_round2.py"

GRADER: list[Mutant] = [
    # ---- issue 25: the grader (rasterlab explain / grade): written from docs/contract.md
    # §9-10, docs/explain.md and the code, without reading the tests
    # ............................................................ judge.py: the lossless rule
    Mutant("I-grader-tie-tolerance-wide", "rasterlab/grading/judge.py",
           "EDGE_TOLERANCE = 0.01", "EDGE_TOLERANCE = 0.5",
           (TRUST, EXPLAIN, CORPUS_VERDICTS),
           "tie pixels within 0.5 px of an edge, not 0.01: nearly every pixel of a dense "
           "mesh is a tie, so a shifted or patched picture is called correct"),
    Mutant("I-grader-ties-of-every-triangle", "rasterlab/grading/judge.py",
           "faces = prep.faces[drawn_faces(prep, bits)]", "faces = prep.faces",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, CORPUS_VERDICTS),
           "the edges of culled (unfilled) triangles count as tie pixels: a defect along a "
           "hidden back face's edge is excused"),
    Mutant("I-grader-unexplained-min-400", "rasterlab/grading/judge.py",
           "UNEXPLAINED_MIN = 4", "UNEXPLAINED_MIN = 400",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, CORPUS_VERDICTS),
           "400 unexplained pixels allowed, not max(4, 0.01% of the drawn region): a "
           "scattered defect of a few hundred pixels is called correct"),
    Mutant("I-grader-unexplained-fraction-1pct", "rasterlab/grading/judge.py",
           "UNEXPLAINED_FRACTION = 1e-4", "UNEXPLAINED_FRACTION = 1e-2",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, CORPUS_VERDICTS),
           "1% of the drawn region may be unexplained, not 0.01%"),
    Mutant("I-grader-no-2x2-block-rule", "rasterlab/grading/judge.py",
           "fit = Fit(n <= allowed and not block,", "fit = Fit(n <= allowed,",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, CORPUS_VERDICTS),
           "a 2x2 block of unexplained pixels (a hole, a patch) within the allowance "
           "is harmless"),
    Mutant("I-grader-bad-at-two", "rasterlab/grading/judge.py",
           "bad = channel_diff(student, picture) > MAX_DIFF",
           "bad = channel_diff(student, picture) >= MAX_DIFF",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, CORPUS_VERDICTS),
           "the lossless rule calls a pixel off by exactly 2 bad (within 2 is allowed)"),
    Mutant("I-grader-drawn-region-both", "rasterlab/grading/judge.py",
           "return drawn(a, background) | drawn(b, background)",
           "return drawn(a, background) & drawn(b, background)",
           (EXPLAIN_RANKING, TRUST, EXPLAIN, GRADE),
           "the drawn region is the pixels drawn in both pictures, not in either (the "
           "allowance, the lossy drawn blocks and the thumbnails' crop shrink)"),
    Mutant("I-grader-lossless-ties-of-correct", "rasterlab/grading/verdict.py",
           "ties.mask(_first_bits(members, k)), box,", "ties.mask(0), box,",
           (EXPLAIN, TRUST, CORPUS_VERDICTS),
           "every lossless candidate is judged with the correct render's tie pixels, not "
           "its own (a flipped or moved mistake's edge ties are in the wrong place)"),
    # ............................................................ judge.py: the lossy rule
    Mutant("I-grader-coef-floor-zero", "rasterlab/grading/judge.py",
           "COEF_FLOOR = 4.0", "COEF_FLOOR = 0.0",
           (TRUST, CORPUS_VERDICTS),
           "lossy units of the quantisation step alone: at high quality an encoder's "
           "rounding or a second save looks like a real difference"),
    Mutant("I-grader-chroma-with-luma-table", "rasterlab/grading/judge.py",
           "q = tables[0 if c == 0 else 1]", "q = tables[0]",
           (ROUND2, TRUST, CORPUS_VERDICTS),
           "Cb and Cr coefficients measured in units of the luminance table's steps"),
    Mutant("I-grader-lossy-hard-40", "rasterlab/grading/judge.py",
           "LOSSY_HARD = 4.0", "LOSSY_HARD = 40.0",
           (TRUST, CORPUS_VERDICTS),
           "a lossy block may be off by 40 units, not 4: a hole of a few pixels in a JPEG "
           "is called correct"),
    Mutant("I-grader-lossy-soft-strict", "rasterlab/grading/judge.py",
           "LOSSY_SOFT = 1.5", "LOSSY_SOFT = 0.5",
           (TRUST, CORPUS_VERDICTS),
           "blocks off by more than 0.5 units (not 1.5) count against the allowance: a JPEG "
           "saved twice or by another encoder is no longer explained"),
    Mutant("I-grader-subsampling-always-420", "rasterlab/grading/student.py",
           'kwargs["subsampling"] = self.subsampling', 'kwargs["subsampling"] = 2',
           (TRUST, CORPUS_VERDICTS),
           "the variants are saved with 4:2:0 whatever the file's chroma subsampling (a "
           "4:4:4 JPEG is compared with copies that lost their chroma)"),
    # ............................................................ verdict.py: told apart, common
    Mutant("I-grader-told-apart-strict", "rasterlab/grading/judge.py",
           "TOLD_APART = 0.2", "TOLD_APART = 0.9",
           (ROUND2, TRUST, CORPUS_VERDICTS),
           "told apart only when the file is nearer by 0.9 of the squared separation: a "
           "JPEG of a mistake saved twice is 'too lossy to tell'"),
    Mutant("I-grader-told-apart-identical-copies", "rasterlab/grading/judge.py",
           "    if sep == 0.0:\n        return False", "    if sep == 0.0:\n        return True",
           (TRUST, CORPUS_VERDICTS),
           "two variants whose copies differ by no more than one step are told apart: the "
           "lower energy wins, a mistake within the noise is named over the correct render"),
    Mutant("I-grader-common-superset", "rasterlab/grading/verdict.py",
           "if all(any(b & mine == mine for b in members[o]) for o in tied):",
           "if all(any(b & mine == b for b in members[o]) for o in tied):",
           (TRUST, CORPUS_VERDICTS),
           "the common picture is the one that has every other's mistakes (the superset): "
           "a mistake within the noise wins over the correct render"),
    Mutant("I-grader-too-lossy-guesses", "rasterlab/grading/verdict.py",
           'if common is None:\n        return Decision("unknown", best, "too-lossy", '
           "tied[1], None, fits), copies",
           "if common is None:\n        common = best",
           (ROUND2, TRUST, CORPUS_VERDICTS),
           "a file too lossy to tell A from B names the nearer one instead of 'unknown: "
           "too lossy to tell'"),
    # ............................................................ quality
    Mutant("I-grader-quality-75-not-enough", "rasterlab/grading/verdict.py",
           "if lossy.quality < judge.MIN_CORRECT_QUALITY:",
           "if lossy.quality <= judge.MIN_CORRECT_QUALITY:",
           (TRUST, CORPUS_VERDICTS),
           "a JPEG of quality 75 is 'too lossy to be called correct' (the rule is below 75)"),
    Mutant("I-grader-quality-65-correct", "rasterlab/grading/verdict.py",
           "if lossy.quality < judge.MIN_CORRECT_QUALITY:",
           "if lossy.quality < judge.MIN_CORRECT_QUALITY - 10:",
           (TRUST, CORPUS_VERDICTS),
           "a JPEG of quality 65 to 74 can be called correct"),
    Mutant("I-grader-quality-from-chroma", "rasterlab/grading/student.py",
           "estimate_quality(np.asarray(tables[0], float))",
           "estimate_quality(np.asarray(tables[-1], float))",
           (TRUST, CORPUS_VERDICTS),
           "the JPEG quality is estimated from the chrominance table: wrong in the note and "
           "in the quality-75 rule"),
    Mutant("I-grader-webp-quality-farthest", "rasterlab/grading/student.py",
           "best = min(ranked[:3], key=lambda q:", "best = max(ranked[:3], key=lambda q:",
           (TRUST, CORPUS_VERDICTS),
           "a lossy WebP's quality is the one whose copy of the correct render is farthest"),
    Mutant("I-grader-webp-lossless-as-lossy", "rasterlab/grading/student.py",
           'b"VP8 " in head', 'b"VP8" in head',
           (TRUST, CORPUS_VERDICTS),
           "a lossless WebP (VP8L) is judged as a lossy file"),
    # also killed by the corpus alone (CORPUS_VERDICTS::test_correct_work_is_correct,
    # the default corpus and RASTERLAB_CORPUS_FULL=1 alike: lab2-flat/strict-edges__jpeg-q90.jpg
    # and, in the full one, strict-edges__numpy-jpeg-q85.jpg are "unknown", not correct)
    Mutant("I-grader-lossy-no-tie-substitution", "rasterlab/grading/verdict.py",
           "out[far] = pixels[far]", "out[far] = picture[far]",
           (ROUND2, TRUST, CORPUS_VERDICTS),
           "the lossy copies keep the variant's tie pixels instead of the file's: a student "
           "whose ties go the other way is off at every edge of a JPEG"),
    # ............................................................ explain.py, judge regions
    Mutant("I-grader-best-not-verdict-picture", "rasterlab/grading/explain.py",
           "    order.remove(dec.picture)\n    order.insert(0, dec.picture)\n", "",
           (TRUST, EXPLAIN_RANKING, EXPLAIN),
           "the ranking (and best) is not led by the verdict's picture: a lossy file's best "
           "is the lowest bad fraction, not the one the verdict names"),
    Mutant("I-grader-region-xy-swapped", "rasterlab/grading/judge.py",
           "return Region(int(len(ys)), int(round(xs.mean())), int(round(ys.mean())),",
           "return Region(int(len(ys)), int(round(ys.mean())), int(round(xs.mean())),",
           (TRUST, EXPLAIN),
           "the region's center is reported as (y, x): 'around (x, y)' names the wrong place"),
    # ............................................................ hints.py
    Mutant("I-grader-hint-lossy-not-saved", "rasterlab/grading/hints.py",
           "theirs = judge.coefficients(saved, tables, sub)",
           "theirs = judge.coefficients(image, tables, sub)",
           (ROUND2, TRUST, HINTS_LUMA),
           "a lossy file's hint candidate is not saved like the file: no hint for a JPEG"),
    Mutant("I-grader-hint-mirror-ties-unmoved", "rasterlab/grading/hints.py",
           "np.ascontiguousarray(correct[:, ::-1]), lambda m: m[:, ::-1]):",
           "np.ascontiguousarray(correct[:, ::-1]), _same):",
           (ROUND2, TRUST, HINTS_LUMA),
           "the mirrored candidate is judged with the correct render's tie pixels unmirrored"),
    Mutant("I-grader-hint-shift-max-2", "rasterlab/grading/hints.py",
           "MAX_SHIFT = 12", "MAX_SHIFT = 2",
           (TRUST, HINTS_LUMA),
           "a shift is looked for up to 2 px only: a picture shifted by 3 px gets no hint"),
    Mutant("I-grader-hint-scale-fy-kept", "rasterlab/grading/verdict.py",
           "prep = replace(base, fx=base.fx * factor, fy=base.fy * factor)",
           "prep = replace(base, fx=base.fx * factor, fy=base.fy)",
           (TRUST, HINTS_LUMA),
           "the scale hint's check renders the model scaled in x only: a scaled picture "
           "never matches, no hint"),
    # ............................................................ grade.py
    Mutant("I-grader-page-folder-unnumbered", "rasterlab/grading/grade.py",
           'return f"{index + 1:04d}-{tail}"', "return tail",
           (GRADE,),
           "the gallery's folders are not numbered: 'a b.png' and 'a_b.png' share a page"),
    Mutant("I-grader-dangling-link-dropped", "rasterlab/grading/grade.py",
           "if entry.is_symlink() and not entry.exists():", "if False:",
           (GRADE,),
           "a dangling link in SUBMISSIONS is dropped, not an 'error' row"),
    Mutant("I-grader-subfolder-first-of-several", "rasterlab/grading/grade.py",
           "if len(images) == 1:", "if len(images) >= 1:",
           (GRADE,),
           "a sub-folder holding several images is graded by its first, not an 'error' row"),
    Mutant("I-grader-thumbnail-whole-image", "rasterlab/grading/pages.py",
           "im = Image.fromarray(np.ascontiguousarray(image[box]))",
           "im = Image.fromarray(np.ascontiguousarray(image))",
           (GRADE,),
           "the gallery's thumbnails and heat maps show the whole image, not the drawn region"),
    Mutant("I-grader-agreement-lossy-raw", "rasterlab/grading/grade.py",
           "reference = ex.lossy.apply(correct) if ex.lossy is not None else correct",
           "reference = correct",
           (GRADE,),
           "a lossy submission's agreement (and heat map) against the correct render as "
           "rendered, not saved like the file"),
]
