"""The design demo: the paper's Fig. 2b analysis for its 12.7 mm steel post."""

from __future__ import annotations

import json
import pathlib

from panodic.design.analysis import DesignSpec, analyse_design, evaluate_setup
from panodic.design.figure import plot_design
from panodic.design.report import analysis_to_dict, format_setup, format_table, setup_to_dict

#: The paper's design case: 12.7 mm post, M = 0.18, 5-50 mm lens, IMX179 sensor, and the body
#: width (107.5 mm, METHODS §2 proposal) that puts five cameras' D_min at 74 mm.
PAPER_POST = DesignSpec(diameter_mm=12.7, magnification=0.18, body_width_mm=107.5)


def run_demo(out_dir) -> dict:
    """Run the design analysis for the paper's 12.7 mm post and write its table, JSON and figure.

    Also scores the multi-biprism cameras of the paper's Fig. 3 (4 cameras, 90 degrees apart,
    D = 260 mm, f = 7.6 mm: 87.2 degrees, 129.3 px).

    Parameters
    ----------
    out_dir : path-like
        Folder to write ``design_table.txt``, ``design.json`` and ``design_fig2b.png`` into
        (created when missing).

    Returns
    -------
    dict
        ``table`` (the printed text), ``analysis`` (the JSON dict), ``fig3_setup`` (dict) and
        ``files`` (name -> path).
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = analyse_design(PAPER_POST)
    fig3 = evaluate_setup(PAPER_POST, 4, 260.0, 7.6)
    table = (
        format_table(result)
        + "\n\nPaper Fig. 3 cameras (no bath): "
        + format_setup(fig3, PAPER_POST)
    )
    data = analysis_to_dict(result)
    data["fig3_setup"] = setup_to_dict(fig3)
    files = {
        "table": out / "design_table.txt",
        "json": out / "design.json",
        "figure": out / "design_fig2b.png",
    }
    files["table"].write_text(table + "\n")
    files["json"].write_text(json.dumps(data, indent=2) + "\n")
    plot_design(result, files["figure"])
    return {"table": table, "analysis": data, "fig3_setup": data["fig3_setup"], "files": files}
