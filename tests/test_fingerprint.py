"""The golden rides: every registered environment drives its recorded rides again to within
the stated tolerance, the fingerprints are those of the recorded rides, and a change far
below any physical significance (a spring rate by one part in a billion) moves a ride past
the tolerance."""

from __future__ import annotations

import dataclasses

import pytest

from mr_suspension_env import fingerprint as fp
from mr_suspension_env.vehicle import make_vehicle


@pytest.mark.parametrize("env_id", list(fp.IDS))
def test_the_environment_drives_its_golden_rides(env_id):
    worst = fp.differences(env_id)
    assert set(worst) >= {f"{d}/{s}" for d in fp.DAMPERS for s in ("observations", "rewards")}
    assert max(worst.values()) <= fp.RTOL, {k: v for k, v in worst.items() if v > fp.RTOL}


@pytest.mark.parametrize("env_id", list(fp.IDS))
def test_the_fingerprint_is_the_digest_of_the_recorded_rides(env_id):
    entry = fp.golden()[env_id]
    assert fp.fingerprint(env_id) == fp._digest(entry["rides"])
    assert len(fp.fingerprint(env_id)) == 12


def test_a_spring_rate_changed_by_one_part_in_a_billion_fails_the_golden_test():
    suv = make_vehicle("suv")
    stiffer = dataclasses.replace(suv, spring_stiffness=suv.spring_stiffness * (1 + 1e-9))
    worst = fp.differences("MRQuarterCar-v0", vehicle=stiffer)
    assert max(worst.values()) > fp.RTOL


def test_an_unknown_environment_has_no_fingerprint():
    with pytest.raises(ValueError, match="no fingerprint of 'MRQuarterCar-v9'"):
        fp.fingerprint("MRQuarterCar-v9")
