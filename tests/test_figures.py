"""Figures: no backend switch in library code, km plan views, legends a reader can follow."""

import subprocess
import sys
import textwrap

import pytest

from armpa_opt import generate_network, load_world, solve_leg, solve_mission
from armpa_opt.world import GridMap


def legend_labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def texts(ax):
    return {t.get_text() for t in ax.texts}


def test_writing_figures_leaves_pyplot_and_the_backend_alone(tmp_path):
    script = textwrap.dedent(
        """
        import sys
        import matplotlib
        from armpa_opt import generate_network, solve_leg, solve_mission
        from armpa_opt.mission.plot import save_route_plot
        from armpa_opt.motion.plot import save_leg_figure
        from armpa_opt.world import GridMap
        net = generate_network(8, seed=1, map_=GridMap.all_water(3000, 3000, 50), n_tasks=4)
        r = solve_mission(net, "brute-force")
        save_route_plot("route.png", net, r.solution)
        leg = solve_leg((0, 0, 5), (1500, 500, 5), seed=0, pop_size=8, iterations=3)
        from armpa_opt.motion.problem import make_leg_problem
        save_leg_figure(make_leg_problem((0, 0, 5), (1500, 500, 5)), {"de": leg}, "leg.png")
        # no backend chosen (matplotlib.use would set one) and pyplot never imported
        print("matplotlib.pyplot" in sys.modules, matplotlib.rcParams._get_backend_or_none())
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["False", "None"]
    for name in ("route.png", "leg.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


def test_route_plot_numbers_the_visit_order_in_km():
    from armpa_opt.mission.plot import plot_route

    net = generate_network(10, seed=2, map_=GridMap.all_water(4000, 4000, 50), n_tasks=6)
    route = solve_mission(net, "brute-force").solution
    ax = plot_route(net, route, map_=GridMap.all_water(4000, 4000, 50))
    assert texts(ax) == {str(i) for i in range(1, len(route) - 1)}
    labels = " | ".join(legend_labels(ax))
    for word in ("start S", "destination D", "waypoint", "route", "visit order"):
        assert word in labels
    assert "km" in ax.get_xlabel() and "km" in ax.get_ylabel()
    assert ax.get_xlim()[1] <= 4.5  # drawn in km, not metres
    assert "land" not in labels  # an all-water map has no land entry


def test_leg_plan_view_legend_names_obstacles_growth_and_drift():
    from armpa_opt.motion.plot import draw_plan
    from armpa_opt.motion.problem import make_leg_problem
    from armpa_opt.world.plot import new_figure

    world = load_world(seed=0)
    a, b = (1400.0, 7200.0, 10.0), (5200.0, 3100.0, 10.0)
    problem = make_leg_problem(
        a, b, grid=world.grid, current=world.current, obstacles=world.leg_obstacles(a, b, rng=3)
    )
    kinds = {o.kind for o in problem.obstacles}
    assert "buoyant" in kinds
    res = solve_leg(problem, seed=0, pop_size=8, iterations=3)
    ax = draw_plan(new_figure().add_subplot(), problem, {"de": res})
    labels = " | ".join(legend_labels(ax))
    for word in ("start", "goal", "buoyant obstacle", "grown boundary", "drift track", "de ("):
        assert word in labels
    assert ax.get_xlabel() == "x east (km)"


def test_world_picture_has_a_legend_and_km_axes():
    from armpa_opt.world.plot import demo_leg, plot_world

    world = load_world(seed=0)
    a, b = demo_leg(world, seed=0)
    ax = plot_world(world, 300.0, obstacles=world.leg_obstacles(a, b), leg=(a, b))
    labels = " | ".join(legend_labels(ax))
    for word in ("land / coast", "leg start", "leg goal", "98 % boundary", "drift track"):
        assert word in labels
    assert ax.get_xlim() == pytest.approx((0.0, 10.0))


@pytest.mark.slow
def test_fig_7_8_legend_and_visit_order():
    from armpa_opt.synchron import ArmpaConfig, build_mission
    from armpa_opt.synchron.report import plot_mission

    cfg = ArmpaConfig.model_validate(
        {
            "network": {"nodes_min": 8, "nodes_max": 8, "n_tasks": 4, "budget": 9000},
            "solvers": {
                "mission_options": {"pop_size": 10, "iterations": 10},
                "motion_options": {"pop_size": 10, "iterations": 10},
            },
            "loop": {"replan_iterations": 5},
        }
    )
    world, net, harness = build_mission(cfg, seed=1)
    result = harness.run(seed=1)
    fig = plot_mission(result, world, net)
    ax = fig.axes[0]
    (legend,) = fig.legends
    labels = " | ".join(t.get_text() for t in legend.get_texts())
    # laid out by hand: the legend, below the map, and the axes' labels fit in the figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    box, page = legend.get_window_extent(renderer), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0
    assert box.y1 <= ax.get_tightbbox(renderer).y0
    for f in (fig, plot_mission(result, world, net, three_d=True)):
        inches = f.get_tightbbox(FigureCanvasAgg(f).get_renderer())  # all drawn, in inches
        assert inches.x0 >= 0 and inches.y0 >= 0
        assert inches.x1 <= f.get_figwidth() and inches.y1 <= f.get_figheight()
    for word in (
        "start S",
        "destination D",
        "waypoint",
        "executed path",
        "mission plan 1",
        "98 % boundary",
        "grown",
    ):
        assert word in labels
    assert texts(ax) >= {str(i) for i in range(1, len(result.route) - 1)}
    assert "km" in ax.get_xlabel()


def test_large_map_is_coarsened_without_losing_a_coast_strip():
    """A 1001 x 1300 map is drawn at a third of its cells; a one-cell land strip and a
    one-cell shallow strip stay visible, and the picture keeps the map's extent."""
    import numpy as np

    from armpa_opt.world.plot import MAP_COLOURS, draw_map, new_figure

    vals = np.ones((1001, 1300))
    vals[:, 650] = 0.0  # land, one cell wide
    vals[500, :] = 0.3  # shallow, one cell high
    grid = GridMap(vals, resolution=10.0)
    ax = new_figure().add_subplot()
    draw_map(ax, grid, max_cells=600)
    img = ax.get_images()[0]
    rgba = np.asarray(img.get_array())
    assert rgba.shape == (334, 434, 4)  # ceil(1001 / 3) x ceil(1300 / 3)
    from matplotlib.colors import to_rgba

    land, shallow = (np.array(to_rgba(c), dtype=np.float32) for c in MAP_COLOURS[:2])
    assert (rgba[:, 650 // 3] == land).all()  # the strip in every row
    assert (rgba[500 // 3, : 650 // 3] == shallow).all()
    x0, x1, y0, y1 = img.get_extent()
    assert (x0, y0) == (0.0, 0.0) and x1 == pytest.approx(434 * 30 * 1e-3)
    assert y1 == pytest.approx(334 * 30 * 1e-3)  # padding beyond the map, clipped by the axes
    small = new_figure().add_subplot()
    draw_map(small, GridMap(vals[:300, :300], resolution=10.0))
    assert np.asarray(small.get_images()[0].get_array()).shape == (300, 300, 4)  # as it is
