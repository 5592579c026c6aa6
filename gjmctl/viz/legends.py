"""Panel legends beside the data, short enough to read.

:func:`legend_outside` puts a panel's legend to the right of its axes. A
legend of more than :data:`LEGEND_ROWS` lines (several runs times nine
joints, say) is folded (:func:`folded_entries`): one entry per colour and
one per line style, each labelled with what its lines have in common (the
run, "θ1", "measured") and, for a style, the components it stands for
("θ1, θ5, θ9"; "measured: θ1, θ5").
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes
from matplotlib.lines import Line2D

#: Most legend rows beside a panel; longer legends are folded.
LEGEND_ROWS = 9
#: Colour of the line-style entries of a folded legend.
STYLE_COLOR = "0.35"
#: Longest label of a folded legend's entry (characters).
LABEL_CHARS = 34


def legend_outside(axes: Axes, runs: Sequence[str] = ()) -> None:
    """The panel's legend to the right of its axes (folded when long), in at most two columns.

    ``runs``: the run labels that start the line labels when several runs overlay.
    """
    handles, labels = axes.get_legend_handles_labels()
    if not handles:
        return
    if len(handles) > LEGEND_ROWS:
        handles, labels = folded_entries(axes, runs)
    axes.legend(
        handles,
        labels,
        fontsize="x-small",
        ncols=min(2, -(-len(handles) // LEGEND_ROWS)),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
    )


def folded_entries(axes: Axes, runs: Sequence[str] = ()) -> tuple[list[Line2D], list[str]]:
    """One legend entry per colour of the labelled lines, then one per line style (and width).

    A colour's label is the run its lines start with (one of ``runs``), else
    the words all its lines share; a style's names the rest of its lines' labels.
    """
    lines = [line for line in axes.get_lines() if not line.get_label().startswith("_")]
    by_colour: dict[str, list[Line2D]] = {}
    by_style: dict[tuple, list[Line2D]] = {}
    for line in lines:
        by_colour.setdefault(str(line.get_color()), []).append(line)
        by_style.setdefault((line.get_linestyle(), line.get_linewidth()), []).append(line)
    handles: list[Line2D] = []
    labels: list[str] = []
    rest: dict[int, str] = {}
    for colour, group in by_colour.items():
        texts = [line.get_label() for line in group]
        run = next((r for r in runs if all(t.startswith(f"{r} ") for t in texts)), None)
        if run is not None:
            label = run
            parts = [t[len(run) + 1 :] for t in texts]
        else:
            words = _common_words(texts)
            label = " ".join(words)
            parts = [" ".join(w for w in t.split() if w not in words) for t in texts]
        rest.update((id(line), part) for line, part in zip(group, parts, strict=True))
        handles.append(Line2D([], [], color=colour, linewidth=1.5))
        labels.append(_shorten(label or "?"))
    if len(by_style) > 1:
        for (style, width), group in by_style.items():
            handles.append(Line2D([], [], color=STYLE_COLOR, linestyle=style, linewidth=width))
            labels.append(_shorten(_style_label([rest[id(line)] for line in group])))
    return handles, labels


def _style_label(parts: list[str]) -> str:
    """What a line style stands for: the words all ``parts`` share, then the others."""
    common = _common_words(parts)
    rest = list(dict.fromkeys(" ".join(w for w in p.split() if w not in common) for p in parts))
    rest = [part for part in rest if part]
    if common and rest:
        return f"{' '.join(common)}: {', '.join(rest)}"
    return " ".join(common) or ", ".join(rest)


def _common_words(labels: list[str]) -> list[str]:
    """The words of the first label that every label has, in order."""
    if not labels:
        return []
    sets = [set(label.split()) for label in labels[1:]]
    return [word for word in labels[0].split() if all(word in other for other in sets)]


def _shorten(text: str) -> str:
    return text if len(text) <= LABEL_CHARS else text[: LABEL_CHARS - 1] + "…"
