"""The runner: one run's loop, seeds, configurations and presets."""

from __future__ import annotations

import numpy as np
import pytest

from suite.errors import ReachError
from suite.runner import (
    RunSpec,
    apply_overrides,
    check_runs,
    derive_seeds,
    execute_run,
    load_config,
    parse_seeds,
)
from suite.runner.execute import build_objective, first_iteration_size
from suite.runner.presets import PRESETS, preset


class ListSink:
    def __init__(self):
        self.items = []

    def put(self, item):
        self.items.append(item)


@pytest.mark.parametrize("spec", [
    RunSpec("sphere-4", "cmaes", 0, 203),
    RunSpec("rosenbrock-4", "more-rls", 1, 150),
    RunSpec("sphere-4-noisy", "random", 2, 64),
])
def test_run_stays_within_budget_and_records_are_consistent(spec, monkeypatch):
    import suite.runner.execute as ex

    monkeypatch.setattr(ex, "FLUSH_SECONDS", 0.0)  # stream every iteration
    sink = ListSink()
    result = execute_run(spec, sink, token=7)
    s = result.summary
    assert s.status == "finished", s.error
    size = first_iteration_size(spec, build_objective(spec.task, 0))
    eps = [r.episodes for r in result.records]
    assert eps[-1] == s.episodes <= spec.budget
    assert s.stop_reason != "budget" or spec.budget - s.episodes < size  # stopped before overshoot
    assert np.all(np.diff(eps) > 0)
    assert [r.iteration for r in result.records] == list(range(len(eps)))
    best = [r.best_so_far for r in result.records]
    assert np.all(np.diff(best) >= 0)
    assert best == list(np.maximum.accumulate([r.best_return for r in result.records]))
    assert s.best_return == best[-1] and s.final_return == result.records[-1].mean_return
    assert s.best_theta.shape == (s.dim,) and s.time_total >= s.time_evaluate + s.time_optimizer
    # the stream carries the same records, in order, tagged with the token
    streamed = [r for token, batch in sink.items for r in batch if token == 7]
    assert streamed == result.records


def test_a_run_stops_in_the_iteration_that_reaches_the_final_target():
    """COCO's rule: the runner stops once the hardest target of the ladder is reached; the
    plain loop (``stop_at_final_target`` off, as the benchmarks use it) goes on."""
    from more import make_optimizer
    from suite.runner.loop import iterate

    spec = RunSpec("sphere-2", "cmaes", 0, 5000)
    result = execute_run(spec)
    s = result.summary
    final = min(s.hits)  # the hardest target of the ladder
    assert s.stop_reason == "final target" and s.hits[final] is not None
    assert s.episodes < spec.budget
    # the target was reached in the last iteration, not before
    last = result.records[-1]
    assert last.error_so_far <= final < result.records[-2].error_so_far
    obj = build_objective("sphere-2", 0)
    opt = make_optimizer("cmaes", dim=2, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0)
    loop = iterate(opt, obj, s.episodes + 200)
    for _ in loop:
        pass
    assert loop.hits[final] is not None and loop.episodes > s.episodes


def test_best_theta_reproduces_best_return_on_a_noise_free_objective():
    spec = RunSpec("rosenbrock-4", "cmaes", 3, 200)
    s = execute_run(spec).summary
    obj = build_objective("rosenbrock-4", 0)
    assert obj(s.best_theta[None])[0] == s.best_return


def test_one_seed_fixes_the_run_and_different_seeds_differ():
    a = execute_run(RunSpec("sphere-4-noisy", "more-rls", 5, 120))
    b = execute_run(RunSpec("sphere-4-noisy", "more-rls", 5, 120))
    c = execute_run(RunSpec("sphere-4-noisy", "more-rls", 6, 120))
    strip = [(r.episodes, r.best_return, r.mean_return, r.sigma, r.entropy) for r in a.records]
    assert strip == [(r.episodes, r.best_return, r.mean_return, r.sigma, r.entropy)
                     for r in b.records]
    assert strip != [(r.episodes, r.best_return, r.mean_return, r.sigma, r.entropy)
                     for r in c.records]
    obj_seed, opt_seed = derive_seeds(5)
    assert obj_seed != opt_seed and derive_seeds(5) == (obj_seed, opt_seed)


@pytest.mark.parametrize("spec", [RunSpec("sphere-2", "cmaes", 0, 600),
                                  RunSpec("hole", "cmaes", 0, 1500)])
def test_first_hits_of_every_target_agree_with_the_iteration_records(spec):
    result = execute_run(spec)
    s = result.summary
    lad = build_objective(spec.task, 0).ladder
    assert list(s.hits) == list(lad.targets)
    assert s.solved_at == s.hits[lad.headline] is not None, "should reach the headline target"
    for target, hit in s.hits.items():
        # the first iteration whose best error so far reaches the target holds the hit
        first = next((r for r in result.records if r.error_so_far <= target), None)
        if first is None:
            assert hit is None
            continue
        before = result.records[first.iteration - 1].episodes if first.iteration else 0
        assert before < hit <= first.episodes
    hits = [h for h in s.hits.values() if h is not None]
    assert hits == sorted(hits)  # harder targets are never reached earlier
    assert s.best_error == result.records[-1].error_so_far <= lad.headline


def test_reaching_run_and_its_evaluation():
    spec = RunSpec("viapoint", "cmaes", 0, 36)
    result = execute_run(spec)
    assert result.summary.status == "finished" and result.summary.dim == 25
    obj = build_objective("viapoint", 0)
    ev = obj.evaluate(np.zeros((2, obj.dim)))
    # the arm held at its start posture: tip (0, 5), 5.66 m from (1, 1) and 7.07 m from (5, 0)
    assert np.allclose(ev.errors, np.hypot(5.0, 5.0)) and not ev.solved.any()
    assert ev.returns.shape == (2,) and ev.solved.dtype == bool
    obj.close()


def test_objective_options_are_part_of_the_run_and_reach_the_objective():
    plain = RunSpec("viapoint", "cmaes", 0, 24)
    goal = RunSpec("viapoint", "cmaes", 0, 24, objective_options={"learn_goal": True})
    assert plain.key != goal.key and RunSpec.from_key(goal.key) == goal
    assert execute_run(plain).summary.dim == 25
    assert execute_run(goal).summary.dim == 30


def test_failure_becomes_a_failed_summary():
    result = execute_run(RunSpec("sphere-4", "cmaes", 0, 100, {"samples": 1}))
    assert result.summary.status == "failed" and "samples" in result.summary.error


@pytest.mark.parametrize("text, seeds", [
    ("0-3", [0, 1, 2, 3]), ("0,2,1", [0, 1, 2]), ("0-2,7", [0, 1, 2, 7]), ("4", [4]),
])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a-b", "3-1", "-1", "1.5"])
def test_parse_seeds_refuses(text):
    with pytest.raises(ReachError, match="^seeds: "):
        parse_seeds(text)


def test_budget_below_one_iteration_is_refused_before_running():
    with pytest.raises(ReachError, match="smaller than one iteration of cmaes on sphere-4"):
        check_runs([RunSpec("sphere-4", "cmaes", 0, 3)])


def test_presets_parse_and_cover_what_they_promise():
    quick = preset("quick").runs()
    assert {s.task for s in quick} == {"viapoint", "hole", "viapoint-noisy", "rosenbrock-8"}
    assert {(s.instance, s.seed) for s in quick} == {(k, 0) for k in range(1, 6)}
    assert {s.optimizer for s in quick} == {"more-rls", "more-ls", "more-blr-published", "cmaes",
                                            "random", "bobyqa"}
    # budgets at which CMA-ES reached 1 cm on every measured seed (docs/results/budgets.md)
    assert {s.task: s.budget for s in quick}["viapoint"] >= 6000
    thesis = preset("thesis").runs()
    budgets = {s.task: s.budget for s in thesis}
    assert set(budgets) == {"rosenbrock-15", "rosenbrock-8", "viapoint"}
    assert budgets["rosenbrock-15"] == 20000 and budgets["viapoint"] == 10000
    # thesis and full report on instances 11-20, one run each (the protocol's rule)
    full = preset("full").runs()
    for runs in (thesis, full):
        assert {(s.instance, s.seed) for s in runs} == {(k, 0) for k in range(11, 21)}
    # full: every built-in optimiser the registry has (optional dependencies installed)
    from more import OPTIMIZERS
    from more.registry import is_available
    assert {s.optimizer for s in full} == {n for n in OPTIMIZERS if is_available(n)}
    import numpy as np

    from more import make_optimizer
    for name in {s.optimizer for s in full if s.task == "rosenbrock-8"}:  # each builds at d = 8
        make_optimizer(name, dim=8, mean=np.zeros(8), sigma=1.0, seed=0)
    assert set(PRESETS) >= {"quick", "thesis", "full"}
    check_runs(quick)


def test_objective_options_in_a_config(tmp_path):
    path = tmp_path / "goal.toml"
    path.write_text('budget = 50\n[[sweep]]\ntasks = ["viapoint"]\n'
                    'objective = { learn_goal = true }\noptimizers = ["cmaes"]\n')
    (spec,) = load_config(path).runs()
    assert spec.objective_options == {"learn_goal": True}
    path.write_text('budget = 50\ntasks = ["viapoint"]\nobjective = { learn_goal = 1 }\n')
    with pytest.raises(ReachError, match="learn_goal': expected true or false, got 1"):
        load_config(path)
    path.write_text('budget = 50\ntasks = ["viapoint"]\nobjective = { lern_goal = true }\n')
    with pytest.raises(ReachError, match="did you mean 'learn_goal'"):
        load_config(path)


@pytest.mark.parametrize("text", ["0-99999999999", f"{2**32}", "0-100000"])
def test_parse_seeds_refuses_sizes_past_any_sweep(text):
    with pytest.raises(ReachError, match="at most 100000"):
        parse_seeds(text)


def test_config_file_and_overrides(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'seeds = "0-1"\noptimizers = ["cmaes", {name = "more-rls", options = {epsilon = 0.3}}]\n'
        'budget = 100\n[[sweep]]\ntasks = ["sphere-4"]\n[[sweep]]\ntasks = ["rosenbrock-4"]\n'
        'budget = 300\nseeds = [5]\n'
    )
    config = load_config(path)
    runs = config.runs()
    assert len(runs) == 2 * 2 + 2 * 1
    assert {(s.task, s.budget) for s in runs} == {("sphere-4", 100), ("rosenbrock-4", 300)}
    assert {s.key.options for s in runs} == {"{}", '{"epsilon":0.3}'}
    over = apply_overrides(config, tasks=["rosenbrock-4", "sphere-2"], optimizers=["random"],
                           seeds=[9]).runs()
    assert {(s.task, s.optimizer, s.seed, s.budget) for s in over} == {
        ("rosenbrock-4", "random", 9, 300), ("sphere-2", "random", 9, 100)}


@pytest.mark.parametrize("text, match", [
    ("budgte = 5\ntasks = ['sphere-4']\n", r"key 'budgte': unknown key; did you mean 'budget'"),
    ("budget = 'many'\ntasks = ['sphere-4']\n", r"key 'budget': expected a positive integer"),
    ("[[sweep]]\ntasks = 'sphere-4'\nbudgets = 5\n", r"key 'sweep\[0\]\.budgets'"),
    ("tasks = [1, 2]\nbudget = 5\n", r"key 'tasks': expected a non-empty list of names"),
    ("seeds = 1.5\ntasks = ['sphere-4']\n", r"key 'seeds': expected seeds like"),
    ("optimizers = [{name = 'cmaes', opts = {}}]\ntasks = ['sphere-4']\n",
     r"key 'optimizers\[0\]\.opts': unknown key"),
    ("tasks = [\n", r"not valid TOML"),
])
def test_config_errors_name_file_key_and_expectation(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ReachError, match=match) as err:
        load_config(path).runs()
    assert str(path) in str(err.value)


def test_instances_in_a_config_and_on_the_command_line(tmp_path):
    path = tmp_path / "inst.toml"
    path.write_text('budget = 50\nseeds = "0-1"\ninstances = "2-3"\noptimizers = ["cmaes"]\n'
                    '[[sweep]]\ntasks = ["viapoint"]\n[[sweep]]\ntasks = ["hole"]\n'
                    'instances = [1]\n')
    config = load_config(path)
    assert sorted((s.task, s.instance, s.seed) for s in config.runs()) == [
        ("hole", 1, 0), ("hole", 1, 1), ("viapoint", 2, 0), ("viapoint", 2, 1),
        ("viapoint", 3, 0), ("viapoint", 3, 1)]
    over = apply_overrides(config, instances=[5])
    assert {s.instance for s in over.runs()} == {5}
    assert len({s.key for s in config.runs()}) == 6  # the instance is part of the key
    path.write_text('budget = 50\ntasks = ["viapoint"]\ninstances = "0-2"\n')
    with pytest.raises(ReachError, match="instances.*integers >= 1"):
        load_config(path)


def test_a_deterministic_optimiser_has_one_run_per_instance(tmp_path):
    specs = [RunSpec("viapoint", "bobyqa", 0, 200, instance=k) for k in (1, 2, 3)]
    bests = [execute_run(s).summary.best_return for s in specs]
    assert len(set(bests)) == 3  # three problems, three runs
    again = execute_run(RunSpec("viapoint", "bobyqa", 5, 200, instance=2)).summary.best_return
    assert again == bests[1]  # the seed does not change a deterministic search
