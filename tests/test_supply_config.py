"""The §8 keys (MODEL.md §8): source.kind, the supply.* parts, linear.circuit, the capacities
from pipe and hose volumes; every bad input one line, exit 2, nothing written."""

import subprocess
import sys
import tomllib

import pytest

from hydraulics.supply import PARAMETERS
from rammer_mj import ConfigError, load_config
from rammer_mj.config import _flatten


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rammer_mj.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_defaults_are_the_pressure_source_and_the_regenerative_circuit():
    c = load_config()
    assert c["source.kind"] == "pressure" and c["linear.circuit"] == "regenerative"
    # the config's supply defaults are the parts' documented ones (docs/supply.md)
    for key, value, *_ in PARAMETERS:
        assert c[key] == value, key


def test_capacities_from_pipe_and_hose_volumes():
    c = load_config(overrides={"linear.V01": 0.01, "linear.V_H1": 0.004,
                               "linear.hose_compressibility": 3e-9})
    # C01 = b_L V01 + b_H V_H1
    assert c["linear.C01"] == pytest.approx(6.8e-10 * 0.01 + 3e-9 * 0.004)
    assert c["linear.C02"] == 2e-12                                          # untouched
    c2 = load_config(overrides={"linear.V_H2": 1e-3})
    assert c2["linear.C02"] == pytest.approx(2e-9 * 1e-3)
    # a longer hose is a larger capacity, through replace() too
    assert c.replace({"linear.V_H1": 0.008})["linear.C01"] > c["linear.C01"]
    # written out and read back (both forms then, agreeing) is the same configuration
    back = load_config(overrides=_flatten(tomllib.loads(c.to_toml())))
    assert back == c


@pytest.mark.parametrize("overrides, needle", [
    ({"linear.V01": 0.01, "linear.C01": 1e-11}, "not both"),
    ({"linear.V_H2": 0.001, "linear.C02": 1e-12}, "not both"),
    ({"linear.V01": 0.0}, "give a volume > 0"),
    ({"supply.accumulator_precharge": 4.6e6}, "relief setting"),
    ({"supply.accumulator_precharge": 4.4e6}, "cut-off"),
    ({"supply.polytropic_exponent": 0.9}, "supply.polytropic_exponent"),
    ({"supply.polytropic_exponent": 1.7}, "supply.polytropic_exponent"),
    ({"supply.accumulator_volume": -1e-3}, "supply.accumulator_volume"),
    ({"linear.V_H1": -0.1}, "linear.V_H1"),
    ({"source.kind": "battery"}, "source.kind"),
    ({"linear.circuit": "tandem"}, "linear.circuit"),
])
def test_bad_supply_input_is_refused(overrides, needle):
    with pytest.raises(ConfigError, match=needle) as err:
        load_config(overrides=overrides)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("args, needle", [
    (["--set", "supply.accumulator_precharge=4.6e6"], "supply.accumulator_precharge"),
    (["--set", "linear.V01=-0.01"], "linear.V01"),
    (["--set", "supply.polytropic_exponent=2"], "supply.polytropic_exponent"),
    (["--set", "linear.V01=0.01", "--set", "linear.C01=1e-11"], "not both"),
])
def test_bad_supply_input_on_the_command_line(tmp_path, args, needle):
    out = tmp_path / "out"
    p = _cli("trial", "--set", "source.kind=pump", *args, "--out", str(out), cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr and not out.exists()
