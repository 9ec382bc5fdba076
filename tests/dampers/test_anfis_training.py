"""Training an ANFIS from damper test data. Tiny problems only: real training is an
experiment (experiments/train_anfis_paper.py)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

import mr_suspension_env  # noqa: E402, F401
from mr_suspension_env import cli  # noqa: E402
from mr_suspension_env.dampers import AnfisDamper, AnfisInput, AnfisNetwork, sinusoid  # noqa: E402
from mr_suspension_env.dampers.anfis_training import (  # noqa: E402
    DamperDataError,
    fit_damper,
    read_test_data,
    train_anfis,
)

KNOWN = AnfisNetwork(
    [
        AnfisInput("u", "-", (0.6, 0.5), (-1.0, 1.0)),
        AnfisInput("w", "-", (0.8, 0.7), (-0.5, 0.8)),
    ],
    [[1.0, -2.0, 0.5], [0.3, 0.8, -1.0], [-1.5, 0.2, 2.0], [0.7, 1.1, 0.1]],
    "-",
)


def known_data(n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    x = rng.uniform([-2.0, -1.5], [2.0, 2.0], size=(n, 2))
    return x, KNOWN(x[:, 0], x[:, 1])


def test_least_squares_recovers_the_consequents_of_a_known_network() -> None:
    """Premise at the true values: one hybrid epoch gives the true consequents."""
    x, y = known_data()
    truth = ([np.array(i.center) for i in KNOWN.inputs], [np.array(i.sigma) for i in KNOWN.inputs])
    result = train_anfis(
        x,
        y,
        mf_counts=(2, 2),
        epochs=1,
        input_names=[("u", "-"), ("w", "-")],
        output_unit="-",
        initial=truth,
        ridge=0.0,
    )
    np.testing.assert_allclose(result.network.consequents, KNOWN.consequents, atol=1e-8)
    assert result.rmse[-1] < 1e-9


@pytest.mark.parametrize("method", ["hybrid", "gradient"])
def test_training_from_a_grid_partition_fits_a_known_network(method: str) -> None:
    x, y = known_data()
    names = [("u", "-"), ("w", "-")]
    epochs = 300 if method == "hybrid" else 600
    result = train_anfis(
        x,
        y,
        mf_counts=(2, 2),
        epochs=epochs,
        method=method,
        learning_rate=0.02,
        input_names=names,
        output_unit="-",
    )
    assert result.rmse[-1] < 0.25 * result.rmse[0]  # the loss falls
    assert result.rmse[-1] < 0.05 * np.std(y)
    fitted = result.network(x[:, 0], x[:, 1])
    assert np.sqrt(np.mean((fitted - y) ** 2)) == pytest.approx(result.rmse[-1], rel=1e-9)


def test_training_is_deterministic() -> None:
    x, y = known_data(200)
    names = [("u", "-"), ("w", "-")]
    a = train_anfis(
        x, y, (2, 2), epochs=30, method="gradient", seed=3, input_names=names, output_unit="-"
    )
    b = train_anfis(
        x, y, (2, 2), epochs=30, method="gradient", seed=3, input_names=names, output_unit="-"
    )
    assert a.rmse == b.rmse
    np.testing.assert_array_equal(a.network.consequents, b.network.consequents)


def write_csv(path, rows, header="test,time,displacement_mm,current_a,force_kn") -> None:
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")


def sinusoid_rows(frequencies=(0.5, 1.5), currents=(0.0, 0.8), samples=100):
    published = AnfisDamper.from_paper()
    rows = []
    for f in frequencies:
        for i in currents:
            t, d, v = sinusoid(0.025, f, cycles=2, samples_per_cycle=samples)
            force = 1e-3 * published.force(d, v, i)
            rows += [
                (f"{f}-{i}", tk, 1e3 * dk, i, fk) for tk, dk, fk in zip(t, d, force, strict=True)
            ]
    return rows


def test_differentiated_velocity_and_training_ring(tmp_path) -> None:
    path = tmp_path / "data.csv"
    write_csv(path, sinusoid_rows())
    data = read_test_data(path)
    *_, v = sinusoid(0.025, 0.5, cycles=2, samples_per_cycle=100)
    middle = slice(50, 150)  # away from the records' ends
    np.testing.assert_allclose(data.velocity[:200][middle], 1e3 * v[middle], rtol=0, atol=0.5)
    ring = data.training_domain()
    assert ring["amplitude_mm"] == pytest.approx(25.0)
    assert ring["frequency_hz"] == pytest.approx([0.5, 1.5], rel=0.01)
    assert ring["current_a"] == [0.0, 0.8]


@pytest.mark.parametrize(
    ("header", "row", "message"),
    [
        ("time,displacement_mm,current_a", (0.0, 1.0, 0.1), "missing a force column"),
        ("time,displacement_in,current_a,force_kn", (0.0, 1.0, 0.1, 0.2), "missing a displacement"),
        ("time,displacement_mm,force_kn", (0.0, 1.0, 0.2), "'current_a'"),
        (
            "time,displacement_mm,displacement_m,current_a,force_kn",
            (0, 1, 0.001, 0.1, 0.2),
            "give displacement once",
        ),
        (
            "time,displacement_mm,current_a,force_kn",
            (0.0, "abc", 0.1, 0.2),
            "row 2: displacement_mm = 'abc'",
        ),
        (
            "time,displacement_mm,current_a,force_kn",
            (0.0, "nan", 0.1, 0.2),
            "row 2: displacement_mm is NaN",
        ),
        (
            "time,displacement_mm,current_a,force_kn",
            (0.0, 1.0, -0.1, 0.2),
            r"row 2: current_a = -0.1 A; currents must be >= 0 A",
        ),
    ],
)
def test_bad_csv_files_fail_clearly(tmp_path, header, row, message) -> None:
    path = tmp_path / "bad.csv"
    write_csv(path, [row] * 20, header)
    with pytest.raises(DamperDataError, match=message):
        read_test_data(path)


def test_time_must_advance(tmp_path) -> None:
    path = tmp_path / "bad.csv"
    write_csv(
        path,
        [(0.0, 1.0, 0.1, 0.2), (0.0, 1.0, 0.1, 0.2)],
        "time,displacement_mm,current_a,force_kn",
    )
    with pytest.raises(DamperDataError, match="time repeats"):
        read_test_data(path)


def test_cli_writes_a_file_the_environment_uses(tmp_path) -> None:
    data, out = tmp_path / "data.csv", tmp_path / "model.json"
    write_csv(data, sinusoid_rows(samples=60))
    assert (
        cli.main(
            [
                "fit-anfis",
                str(data),
                "--out",
                str(out),
                "--mfs",
                "2,2,2",
                "--epochs",
                "15",
                "--quiet",
            ]
        )
        == 0
    )
    document = json.loads(out.read_text())
    assert document["training"]["epochs"] == 15
    damper = AnfisDamper.from_file(out)
    assert damper.network.n_rules == 8
    assert damper.domain.velocity_outer == pytest.approx(2 * np.pi * 1.5 * 0.025, rel=0.01)
    # the file round-trips: the loaded network equals the trained one
    trained, _ = fit_damper(read_test_data(data), mf_counts=(2, 2, 2), epochs=15)
    np.testing.assert_allclose(
        trained.network_force(10.0, 100.0, 0.4), damper.network_force(10.0, 100.0, 0.4), rtol=1e-12
    )
    env = gym.make("MRQuarterCar-v0", damper=damper, episode_length=0.2)
    env.reset(seed=0)
    for _ in range(20):
        obs, *_ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs))


def test_cli_reports_bad_data(tmp_path, capsys) -> None:
    data = tmp_path / "data.csv"
    write_csv(data, [(0.0, 1.0, 0.1)], "time,displacement_mm,current_a")
    assert cli.main(["fit-anfis", str(data), "--out", str(tmp_path / "m.json")]) == 2
    assert "missing a force column" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (sinusoid_rows(currents=(0.4,), samples=60), r"one current only \(0.4 A\)"),
        (sinusoid_rows(frequencies=(1.0,), samples=60), r"one frequency only \(0.998-0.998 Hz\)"),
    ],
)
def test_what_the_data_must_span_is_checked_before_training(tmp_path, capsys, rows, message):
    data = tmp_path / "data.csv"
    write_csv(data, rows)
    seen = []
    with pytest.raises(DamperDataError, match=message):
        fit_damper(read_test_data(data), epochs=5, callback=lambda *a: seen.append(a))
    assert not seen  # no epoch was trained
    assert cli.main(["fit-anfis", str(data), "--out", str(tmp_path / "m.json")]) == 2
    assert "error: the data hold one" in capsys.readouterr().err


def test_an_unwritable_output_is_refused_before_training(tmp_path, capsys) -> None:
    data = tmp_path / "data.csv"
    write_csv(data, sinusoid_rows(samples=60))
    missing = tmp_path / "no" / "such" / "m.json"
    assert cli.main(["fit-anfis", str(data), "--out", str(missing), "--epochs", "5"]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and "does not exist" in err
    assert not missing.exists()


def test_a_folder_as_output_is_refused_before_training(tmp_path, capsys) -> None:
    data = tmp_path / "data.csv"
    write_csv(data, sinusoid_rows(samples=60))
    assert cli.main(["fit-anfis", str(data), "--out", str(tmp_path), "--epochs", "5"]) == 2
    assert "it is a folder" in capsys.readouterr().err


def test_a_diverged_training_writes_nothing(tmp_path) -> None:
    data = tmp_path / "data.csv"
    write_csv(data, sinusoid_rows(samples=60))
    out = tmp_path / "m.json"
    with pytest.raises(DamperDataError, match="diverged"):
        fit_damper(read_test_data(data), out, epochs=3, method="gradient", learning_rate=1e30)
    assert not out.exists()


def test_zero_epochs_is_refused_by_the_command_line(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit):
        cli.main(["fit-anfis", "data.csv", "--out", str(tmp_path / "m.json"), "--epochs", "0"])
    assert "--epochs takes an integer >= 1" in capsys.readouterr().err


def test_a_binary_file_is_refused_as_test_data(tmp_path, capsys) -> None:
    data = tmp_path / "data.csv"
    data.write_bytes(b"\x00\x01\xff\xfe binary")
    assert cli.main(["fit-anfis", str(data), "--out", str(tmp_path / "m.json")]) == 2
    assert "cannot read it as CSV text" in capsys.readouterr().err
