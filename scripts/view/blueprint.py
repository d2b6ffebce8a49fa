#!/usr/bin/env python3
"""The Rerun blueprint of a handctl grasp recording (docs/view.md): the hand
and the object in 3-D beside the tracker's errors and the commanded joint
angles, the time panel on the `sample` timeline, paused.

    .venv/bin/python scripts/view/blueprint.py handctl.rbl
    rerun box.rrd handctl.rbl

Needs rerun-sdk (tests/python/requirements-view.txt)."""

import sys

import rerun.blueprint as rrb


def grasp_blueprint(collapse_panels=False):
    """The layout: 3-D hand on the left, time series on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="hand and object",
                origin="/hand",
                eye_controls=rrb.EyeControls3D(position=[-70.0, -150.0, 90.0], look_target=[40.0, 20.0, -30.0]),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="tracking error, mm", origin="/grasp/error/position_mm"),
                rrb.TimeSeriesView(name="tracking error, deg", origin="/grasp/error/orientation_deg"),
                rrb.TimeSeriesView(name="commanded joints, deg", origin="/joints/commanded"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="sample", play_state="following"),
        collapse_panels=collapse_panels,
    )


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: blueprint.py OUT.rbl")
    grasp_blueprint().save("handctl sim", sys.argv[1])


if __name__ == "__main__":
    main()
