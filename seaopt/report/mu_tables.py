"""The mu study as Markdown: :func:`mu_study_markdown` and its table, :func:`comparison_markdown`.

:func:`seaopt.robust.mu_study.mu_study` returns a :class:`~seaopt.robust.mu_study.MuStudy`
(data only; its comparison table as rows is :meth:`~seaopt.robust.mu_study.MuStudy.rows`);
this module writes its text for ``mu.md`` and ``report.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # only the type is named: the study is imported when it runs (seaopt.report.mu)
    from ..robust.mu_study import MuStudy

__all__ = ["comparison_markdown", "mu_study_markdown"]


def comparison_markdown(rows: list[list[Any]]) -> str:
    """A Markdown table of :func:`seaopt.robust.mu_study.comparison_rows`.

    Parameters
    ----------
    rows : list of list
        A header row, then one row per metric (booleans as "yes"/"no", floats to four
        significant digits, anything else through ``str``).

    Returns
    -------
    str
        The table, ending in a newline.
    """
    def cell(v: Any) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    lines = ["| " + " | ".join(cell(v) for v in rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows[1:]]
    return "\n".join(lines) + "\n"


def mu_study_markdown(study: MuStudy) -> str:
    """The uncertainty and the weight's coverage, the comparison table and the mu-NLP verdicts.

    Parameters
    ----------
    study : MuStudy
        From :func:`seaopt.robust.mu_study.mu_study`.

    Returns
    -------
    str
        Markdown (no heading).
    """
    w = study.setup.weight
    head = (f"Uncertainty: I_l in [{study.setup.range.lo:g}, {study.setup.range.hi:g}] kg m^2; model "
            f"`{study.setup.model}`; multiplicative weight coverage min |W|/envelope = {w.coverage:.4f} "
            f"(DC end), {w.coverage_ridge:.3f} on the resonance ridge (safety {w.safety:g}).\n\n")
    verdicts = "".join(f"- mu NLP `{d.use}`: mu_RP {d.solve.mu_peak:.4f} "
                       f"(sampled {d.solve.gamma:.4f}), IPOPT {d.solve.return_status}, "
                       f"robust (mu_RP < 1 and every load stable): "
                       f"{d.robust}, report requirements met: {d.evaluation.feasible}\n"
                       for d in study.nlp)
    return head + comparison_markdown(study.rows()) + ("\n" + verdicts if verdicts else "")
