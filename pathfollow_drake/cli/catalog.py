"""One line about each named scenario (``scenarios.yaml``) and study (``studies.yaml``):
what ``pathfollow-drake scenarios`` prints.

A test checks that every named entry has its line here and that no line names an
entry that does not exist, so adding a named scenario or study means adding its line.
"""

__all__ = ["SCENARIOS", "STUDIES", "describe"]

#: Named scenario -> what it runs.
SCENARIOS = {
    "paper": "the paper's study (Sec. 7), with the model errors of Sec. 7.2",
    "paper-ideal": "paper with the exact model in the controller",
    "line-arc-line": "a line, a quarter arc to the left, a line (exact model)",
    "paper-limited": "paper-ideal with effort, rate and position limits",
    "paper-contact": "paper-ideal on Drake's contact physics (SAP, 1 ms)",
    "paper-contact-reduced": "paper-contact on the reduced model (Eq. 7)",
    "paper-contact-errors": "paper-contact with the model errors of Sec. 7.2",
}

#: Named study -> what it varies.
STUDIES = {
    "paper-robustness": "paper, 200 runs of 20 s: masses, inertias, gravity, disturbance",
}


def describe() -> list[str]:
    """``pathfollow-drake scenarios``: one line per named scenario, then per study."""
    from ..scenario import list_scenarios
    from ..study import list_studies

    width = max(len(n) for n in [*list_scenarios(), *list_studies()])
    lines = ["scenarios (pathfollow-drake run --scenario NAME):"]
    lines += [f"  {n:<{width}}  {SCENARIOS.get(n, '')}".rstrip() for n in list_scenarios()]
    lines += ["studies (pathfollow-drake study NAME):"]
    lines += [f"  {n:<{width}}  {STUDIES.get(n, '')}".rstrip() for n in list_studies()]
    return lines
