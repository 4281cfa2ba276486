"""Checks shared by the figure tests (tests/study/test_plots.py, test_trace_plots.py): labels
read on one line, panels found by their label, nothing drawn outside the figure."""
import re


def ylabel(ax) -> str:
    return ax.get_ylabel().replace("\n", " ")


def panels(fig, pattern: str):
    return [ax for ax in fig.axes if re.search(pattern, ylabel(ax))]


def assert_nothing_clipped(fig):
    """Every axis label, title and the suptitle lie inside the figure, and no two y-labels
    (nor a y-label and the suptitle) overlap."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    texts = [t for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title,
                                           ax._left_title)
             if t.get_text()] + [fig._suptitle]
    for text in texts:
        box = text.get_window_extent(renderer)
        assert box.x0 >= page.x0 - 1 and box.x1 <= page.x1 + 1, text.get_text()
        assert box.y0 >= page.y0 - 1 and box.y1 <= page.y1 + 1, text.get_text()
    boxes = [ax.yaxis.label.get_window_extent(renderer) for ax in fig.axes
             if ax.get_ylabel()] + [fig._suptitle.get_window_extent(renderer)]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b), (a, b)
