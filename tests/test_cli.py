"""The ``hazardval`` command line: help, one-line argument errors, run, table, sweep."""

from __future__ import annotations

import click
import numpy as np
import pytest
import xarray as xr

import hazardval
from hazardval import cli
from hazardval.experiments import run_sweep
from hazardval.experiments.stages import stage

import sweep_helpers as H


def invoke(capsys, *args):
    """Run ``hazardval ARGS`` in this process: ``(status, stdout, stderr)``."""
    with pytest.raises(SystemExit) as done:
        cli.main(list(args))
    out = capsys.readouterr()
    return done.value.code, out.out, out.err


# --------------------------------------------------------------------------- help
COMMANDS = ["bench", "build", "bundle", "calibrate", "claims", "reproduce", "run", "sweep", "table"]  # the commands of hazardval.cli


def test_every_command_is_listed_in_the_top_level_help(capsys):
    status, out, _ = invoke(capsys, "--help")
    assert status == 0
    # Exactly these: a new command must join COMMANDS, and so the help tests below.
    assert sorted(cli.cli.commands) == COMMANDS
    listed = [line.split()[0] for line in out.split("Commands:", 1)[1].splitlines() if line.strip()]
    assert listed == COMMANDS


@pytest.mark.parametrize("name", COMMANDS)
def test_help_of_every_command_shows_the_defaults(capsys, name):
    status, out, err = invoke(capsys, name, "--help")
    assert status == 0 and err == ""
    assert out.startswith(f"Usage: hazardval {name}")
    command = cli.cli.commands[name]
    ctx = click.Context(command, info_name=name, **command.context_settings)
    for param in command.params:
        assert not getattr(param, "hidden", False), f"{name}: hidden option {param.name} (no shims)"
        if (not isinstance(param, click.Option) or param.name == "help"
                or (param.is_flag and not param.secondary_opts)):
            continue  # an on/off flag is off unless given
        names, text = param.get_help_record(ctx)
        assert "default" in text.lower(), f"{name} {names}: no default shown in {text!r}"
        assert param.opts[0] in out


def test_help_shows_concrete_default_values(capsys):
    _, out, _ = invoke(capsys, "run", "--help")
    for shown in ("clustered", "0.1", "0.7", "20", "behavioral(alpha=0.8,eta=2)"):
        assert shown in out
    _, out, _ = invoke(capsys, "sweep", "--help")
    assert "results/<stage>.nc" in out and "default: resume" in out


def test_version(capsys):
    status, out, _ = invoke(capsys, "--version")
    assert status == 0 and hazardval.__version__ in out


# --------------------------------------------------------------------------- argument errors
BAD = [
    (["sweep", "stage3"], "STAGE"),
    (["sweep", "stage1", "--seeds", "x"], "--seeds"),
    (["sweep", "stage1", "--seeds", "0"], "--seeds"),
    (["sweep", "stage1", "--set", "bogus=1"], "bogus"),
    (["sweep", "stage1", "--set", "grid_size"], "--set"),
    (["sweep", "stage1", "--set", "grid_size=2"], "grid_size"),
    (["sweep", "stage1", "--set", "deployments=many"], "deployments"),
    (["sweep", "stage1", "--objective", "foo"], "foo"),
    (["sweep", "stage1", "--objective", "behavioral(alpha=-1,eta=1)"], "alpha"),
    (["sweep", "stage1", "--objective", "behavioral(alpha=0.5)"], "eta"),
    (["sweep", "stage1", "--densities", "a,b"], "--densities"),
    (["sweep", "stage1", "--structures", "spiral"], "structure"),
    (["sweep", "stage1", "--workers", "0"], "--workers"),
    (["sweep", "stage1", "--scheduler", "localhost"], "scheduler"),
    (["sweep", "stage1", "--out", "{tmp}/no/such/folder/x.nc"], "out"),
    (["sweep", "stage1", "--bogus"], "--bogus"),
    (["run", "--seeds", "x"], "--seeds"),
    (["run", "--structure", "spiral"], "--structure"),
    (["run", "--objective", "foo"], "foo"),
    (["run", "--set", "horizon=99"], "horizon"),
    (["run", "--density", "1.5"], "density"),
    (["table", "{tmp}/missing.nc"], "missing.nc"),
    (["frobnicate"], "frobnicate"),
]


@pytest.mark.parametrize("args, word", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_arguments_give_one_line_and_status_2(capsys, tmp_path, monkeypatch, args, word):
    monkeypatch.chdir(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if args[0] == "sweep" and "--out" not in args:
        args += ["--out", str(tmp_path / "x.nc")]
    status, out, err = invoke(capsys, *args)
    assert status == 2, (status, out, err)
    H.one_line_error_text(err, word)
    assert list(tmp_path.iterdir()) == [], "a failed command left files behind"


@pytest.mark.slow  # each starts a Python process (the in-process twins above are in the everyday tier)
@pytest.mark.parametrize("args, word", [
    (["sweep", "stage1", "--seeds", "x"], "--seeds"),
    (["sweep", "stage1", "--set", "grid_size=2", "--out", "x.nc"], "grid_size"),
    (["table", "missing.nc"], "missing.nc"),
])
def test_bad_arguments_in_a_real_process(tmp_path, args, word):
    result = H.run_cli(args, cwd=tmp_path)
    H.one_line_error(result, word)
    assert result.stdout == ""


def test_table_on_a_file_that_is_not_a_dataset(capsys, tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    other = tmp_path / "other.nc"
    xr.Dataset({"x": ("t", [1.0, 2.0])}).to_netcdf(other, engine="h5netcdf")
    for path in (junk, other):
        status, out, err = invoke(capsys, "table", str(path))
        assert status == 2 and out == ""
        H.one_line_error_text(err, str(path))


# --------------------------------------------------------------------------- run
def test_run_prints_the_table_of_independent_single_runs(capsys):
    status, out, err = invoke(capsys, "run", "--seeds", "3", "--set", "grid_size=7", "--set", "deployments=4")
    assert status == 0, err
    lines = out.strip().splitlines()
    header = lines[0]
    for title in ("Entropy", "Hazard risk", "Total risk", "Losses", "Hazard loss", "Malf. loss"):
        assert title in header
    rows = {line.split("  ")[0].strip(): line for line in lines[2:]}
    names = {"Shannon": "shannon", "Risk-pen. Shannon (η=2)": "risk_penalized(eta=2)",
             "Beh. risk (α=1, η=2)": "behavioral(alpha=1,eta=2)", "Beh. risk (α=0.8, η=2)": "behavioral(alpha=0.8,eta=2)",
             "Chance Shannon (δ=0.35)": "chance_constrained(delta=0.35)"}
    assert set(rows) == set(names), rows
    scenario = hazardval.Scenario(structure="clustered", density=0.1, lethality=0.7, grid_size=7, deployments=4)
    for name, label in names.items():
        runs = [hazardval.simulate(scenario, label, seed).metrics for seed in range(3)]
        for metric in ("entropy_reduction", "hazard_risk", "losses"):
            mean = np.mean([r[metric] for r in runs])
            assert f"{mean:.2f} [" in rows[name], (name, metric, mean, rows[name])


def test_run_with_other_facets_and_methods(capsys):
    status, out, _ = invoke(capsys, "run", "--structure", "gradient", "--density", "0.2", "--lethality", "0.9",
                            "--seeds", "2", "--objective", "shannon", "--objective", "behavioral(alpha=0.5,eta=0)",
                            "--set", "grid_size=7", "--set", "deployments=4", "--set", "horizon=3")
    assert status == 0
    scenario = hazardval.Scenario(structure="gradient", density=0.2, lethality=0.9, grid_size=7, deployments=4, horizon=3)
    mean = np.mean([hazardval.simulate(scenario, "behavioral(alpha=0.5,eta=0)", s).metrics["hazard_risk"] for s in (0, 1)])
    row = next(line for line in out.splitlines() if line.startswith("Beh. IG (α=0.5)"))
    assert f"{mean:.2f} [" in row


# --------------------------------------------------------------------------- table
@pytest.fixture(scope="module")
def paper_dataset(tmp_path_factory):
    path = tmp_path_factory.mktemp("table") / "s1.nc"
    methods = [*H.PAPER_METHODS, "behavioral(alpha=0.5,eta=0)"]
    dataset = run_sweep(stage("stage1", seeds=3, objectives=methods, scenario={"grid_size": 7, "deployments": 6}),
                        out=path, workers=1, progress=False)
    return path, dataset


def test_table_vs_paper(capsys, paper_dataset):
    path, ds = paper_dataset
    status, out, err = invoke(capsys, "table", str(path), "--vs-paper")
    assert status == 0, err
    assert "ours vs paper (delta)" in out
    shannon = next(line for line in out.splitlines() if line.startswith("Shannon"))
    ours = ds["entropy_reduction"].sel({"objective": "shannon"}).values.mean()
    assert f"{ours:6.2f} vs  41.72 ({ours - 41.72:+.2f})" in shannon
    ours = ds["malfunction_losses"].sel({"objective": "shannon"}).values.mean()
    assert f"{ours:6.2f} vs   7.36 ({ours - 7.36:+.2f})" in shannon
    beh = next(line for line in out.splitlines() if line.startswith("Beh. risk (α=0.8, η=2)"))
    ours = ds["hazard_risk"].sel({"objective": "behavioral(alpha=0.8,eta=2)"}).values.mean()
    assert f"{ours:6.2f} vs   9.49 ({ours - 9.49:+.2f})" in beh
    assert "Beh. IG" not in out  # not one of the paper's rows
    assert out.splitlines()[0] == "profile: defaults"  # the profile the dataset records
    assert len(out.strip().splitlines()) == 1 + 2 + 5


def test_table_plain_and_method_filter(capsys, paper_dataset):
    path, ds = paper_dataset
    status, out, _ = invoke(capsys, "table", str(path))
    assert status == 0
    assert len(out.strip().splitlines()) == 1 + 2 + 6 and "Beh. IG (α=0.5)" in out
    status, out, _ = invoke(capsys, "table", str(path), "--objective", "chance_constrained(delta=0.35)")
    assert status == 0
    lines = out.strip().splitlines()[1:]  # after the profile line
    assert len(lines) == 3 and lines[2].startswith("Chance Shannon (δ=0.35)")
    mean = ds["total_risk"].sel({"objective": "chance_constrained(delta=0.35)"}).values.mean()
    assert f"{mean:.2f} [" in lines[2]
    status, _, err = invoke(capsys, "table", str(path), "--objective", "shannon(eta=1)")
    assert status == 2
    H.one_line_error_text(err)


def test_table_refuses_a_dataset_of_another_profile(capsys, paper_dataset):
    path, _ = paper_dataset
    status, _, err = invoke(capsys, "table", str(path), "--profile", "calibrated")
    assert status == 2 and "was made under profile 'defaults', not 'calibrated'" in err
    H.one_line_error_text(err)


def test_table_vs_paper_without_paper_methods(capsys, tmp_path):
    path = tmp_path / "other.nc"
    run_sweep(stage("stage1", seeds=2, objectives=["behavioral(alpha=0.3,eta=8)"], structures=["uniform"], scenario=H.TINY),
              out=path, workers=1, progress=False)
    status, _, err = invoke(capsys, "table", str(path), "--vs-paper")
    assert status == 2
    H.one_line_error_text(err, "paper")


# --------------------------------------------------------------------------- sweep
def test_sweep_writes_the_dataset_and_prints_the_table(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = invoke(capsys, "sweep", "stage2", "--seeds", "2", "--structures", "uniform,gradient",
                              "--densities", "0.05", "--lethalities", "0.5,0.9", "--objective", "shannon",
                              "--objective", "risk_penalized(eta=4)", "--set", "grid_size=7", "--set", "deployments=4",
                              "--no-progress", "--workers", "1")
    assert status == 0, err
    path = tmp_path / "results" / "stage2.nc"
    assert out.splitlines()[0] == f"wrote results/stage2.nc ({2 * 2 * 2 * 2} runs)"
    assert "Risk-pen. Shannon (η=4)" in out
    with xr.open_dataset(path) as ds:
        assert dict(ds.sizes) == {"structure": 2, "density": 1, "lethality": 2, "objective": 2, "seed": 2}
        assert ds.attrs["stage"] == "stage2"
        assert ds.attrs["command"].startswith("hazardval sweep stage2 --seeds 2")
        scenario = hazardval.Scenario(structure="gradient", density=0.05, lethality=0.9, grid_size=7, deployments=4)
        want = hazardval.simulate(scenario, "risk_penalized(eta=4)", 1).metrics["entropy_reduction"]
        got = ds["entropy_reduction"].sel({"structure": "gradient", "lethality": 0.9,
                                           "objective": "risk_penalized(eta=4)", "seed": 1}).item()
        assert got == want


def test_a_failed_book_build_prints_its_details_other_errors_one_line(monkeypatch, capsys):
    from hazardval.book.build import BookBuildError

    def failing_build(*args, **kwargs):
        raise BookBuildError("the book build failed (2 warnings)\nWARNING: page.md:3: undefined label\nlog tail")

    monkeypatch.setattr(cli, "build_existing", failing_build)
    with pytest.raises(SystemExit) as done:
        cli.main(["build"])
    err = capsys.readouterr().err
    assert done.value.code == 2
    assert err.startswith("hazardval: error: the book build failed (2 warnings)\n")
    assert "WARNING: page.md:3: undefined label\nlog tail" in err

    def failing_input(*args, **kwargs):
        raise hazardval.InputError("a bad page\nsecond line not shown")

    monkeypatch.setattr(cli, "build_existing", failing_input)
    with pytest.raises(SystemExit):
        cli.main(["build"])
    err = capsys.readouterr().err
    assert err == "hazardval: error: a bad page\n"
