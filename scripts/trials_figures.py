"""Figures of `go2trav trials`: every path on the ground-truth map and the final tau maps.

:func:`paths_figure` draws ``OUT/paths.png`` (also used by :mod:`scripts.campaign_report`);
:func:`_tau_figures` writes ``OUT/tau_<method>.png``. Used by :mod:`scripts.trials`, which
re-exports :func:`paths_figure`.
"""

from __future__ import annotations

from pathlib import Path


def paths_figure(results: list[dict], world_textures, ground_truth):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    gt = ground_truth
    scn = gt.scenario
    colours = np.array([world_textures[n].reshape(-1, 3).mean(0) / 255.0 for n in gt.surface_names])
    fig, ax = plt.subplots(figsize=(9, 9 * scn.size[1] / scn.size[0] + 0.5))
    ax.imshow(
        np.transpose(colours[gt.labels], (1, 0, 2)), origin="lower", extent=(0, scn.size[0], 0, scn.size[1]), alpha=0.8
    )
    cmap = plt.get_cmap("tab10")
    styles = ("-", "--", ":", "-.")
    methods = sorted({r["method"] for r in results})
    for i, m in enumerate(methods):  # distinct dashes: identical paths (e.g. clp = offline) stay visible
        for j, r in enumerate(x for x in results if x["method"] == m and x.get("trajectory")):
            tr = np.asarray(r["trajectory"])
            ax.plot(
                tr[:, 0],
                tr[:, 1],
                color=cmap(i),
                ls=styles[i % len(styles)],
                lw=1.6 - 0.25 * (i % 3),
                alpha=0.85,
                label=m if j == 0 else None,
            )
    ax.plot(*scn.start[:2], "o", color="green", ms=8, mec="k")
    ax.plot(*scn.goal[:2], "*", color="red", ms=14, mec="k")
    if ax.get_legend_handles_labels()[1]:  # no path to label when every trial crashed before moving
        ax.legend(loc="upper right", fontsize=8)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"{scn.name}: paths of every trial")
    return fig


def _tau_figures(taus: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from scripts.io import save_figure_atomic

    for method, tau in taus.items():
        t = np.asarray(tau)
        fig, ax = plt.subplots(figsize=(8, 6))
        cmap = plt.get_cmap("RdYlGn").with_extremes(bad=(0.75, 0.75, 0.75))
        im = ax.imshow(
            np.ma.masked_invalid(t.T),
            origin="lower",
            cmap=cmap,
            vmin=0,
            vmax=1,
            extent=(0, t.shape[0] * 0.1, 0, t.shape[1] * 0.1),
        )
        fig.colorbar(im, ax=ax, label="tau (grey: unknown)")
        ax.set(xlabel="x (m)", ylabel="y (m)", title=f"final tau map: {method}")
        save_figure_atomic(fig, out / f"tau_{method}.png")
