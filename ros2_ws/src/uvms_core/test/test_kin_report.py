"""Mobility and rank of N for every thesis scenario (the report CLI)."""
from __future__ import annotations

from uvms_core.kinematics.report import all_scenarios, analyse, main

# (F_b, l, F_N, rank N, #secondary, rank N_s) — App. C: C.51, C.61, C.65, C.86; §4.1.4 (4.13, 4.21)
EXPECTED = {
    "one UVMS, one arm": (9, 1, 6, 3, 3, 3),
    "one UVMS, two arms": (18, 2, 12, 6, 6, 6),
    "two UVMS, one arm each": (21, 2, 15, 6, 6, 6),
    "two UVMS, two arms each": (33, 4, 21, 12, 12, 12),
    "one UVMS, one arm, obstacle": (12, 2, 6, 6, 8, 6),
    "spatial UVMS, one arm": (18, 1, 12, 6, 6, 6),
    "spatial 1 UVMS x 2 arms": (36, 2, 24, 12, 12, 12),
    "spatial 2 UVMS x 1 arms": (42, 2, 30, 12, 12, 12),
    "spatial 2 UVMS x 2 arms": (66, 4, 42, 24, 24, 24),
}


def test_every_scenario_mobility_and_rank():
    rows = {r.name: r for r in map(analyse, all_scenarios())}
    assert set(rows) == set(EXPECTED)
    for name, (dof, circuits, mob, rank_n, n_s, rank_ns) in EXPECTED.items():
        r = rows[name]
        assert (r.dof, r.circuits, r.mobility, r.rank_n, r.secondary, r.rank_ns) == (
            dof, circuits, mob, rank_n, n_s, rank_ns)
        assert r.mobility == r.dof - r.order * r.circuits
        assert r.condition_ns < 1e3


def test_cli_prints_table(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "| two UVMS, two arms each | C.3.4 / §7.4.1 | 3 | 33 | 4 | 12 | 21 | 12 |" in out

