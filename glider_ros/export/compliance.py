"""Running the IOOS compliance checker (with the glider DAC and OG1 plugins) on exported files,
offline (``glider-export --check``, the tests): the checkers are the real ones. The glider
DAC plugin fetches the NCEI
vocabulary tables (project, platform, instrument and institution names from NCEI's IOOS-NGDAC
ISO record, and the sea names) when it is built; offline they come from the copies
cc_plugin_glider ships with its own tests (``cc_plugin_glider/tests/data/ncei_metadata.xml``
and ``seanames.xml``, parsed by the plugin's own code: the ISO record served to its fetch,
the sea names through its ``SEA_NAME_TABLE`` setting), so ``check_ncei_tables`` and the sea
name of the global attributes check run against real tables. The OG1 plugin's NERC
vocabulary URI check fetches the OG1 collection from vocab.nerc.ac.uk, of which no checker
package ships a copy: it is skipped. Each report (JSON) is kept in a directory the caller
names (the tests: ``runs/test-artifacts/compliance/``)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from unittest import mock

import cc_plugin_glider
from cc_plugin_glider import glider_dac
from cc_plugin_glider.glider_dac import GliderCheck
from compliance_checker.runner import CheckSuite, ComplianceChecker

#: the NCEI tables as cc_plugin_glider ships them (its tests' data)
NCEI_TABLES = Path(cc_plugin_glider.__file__).parent / 'tests' / 'data'
NCEI_ISO_URL = ('https://www.ncei.noaa.gov/access/metadata/landing-page/bin/iso?id=gov.noaa.'
                'nodc:IOOS-NGDAC;view=xml;responseType=text/xml')
#: checks that need the network and have no shipped copy: (checker, check) -> what they fetch
OFFLINE = {('og', 'check_variables_og1_url'): 'NERC OG1 vocabulary'}


class _Shipped:
    """A response of the NCEI ISO record from the shipped copy."""

    def __init__(self, path: Path) -> None:
        self.content = path.read_bytes()

    def raise_for_status(self) -> None:
        """It was found."""


@contextmanager
def _shipped_tables() -> Iterator[None]:
    """The plugin's fetch of the NCEI ISO record answered from the shipped copy (any other
    URL refused), the sea names from the shipped table (``SEA_NAME_TABLE``)."""
    def get(url: str, *args: Any, **kwargs: Any) -> _Shipped:
        if url != NCEI_ISO_URL:
            raise AssertionError(f'the glider DAC plugin fetched {url} (offline)')
        return _Shipped(NCEI_TABLES / 'ncei_metadata.xml')

    with mock.patch.object(glider_dac.requests, 'get', get), \
            mock.patch.dict(os.environ, {'SEA_NAME_TABLE': str(NCEI_TABLES / 'seanames.xml')}):
        yield


class ShippedTablesGliderCheck(GliderCheck):
    """The released glider DAC checker, its NCEI tables read from the shipped copies."""

    def __init__(self, options: Any = None) -> None:
        with _shipped_tables():
            super().__init__(options)


def check(path: Path, test: str, name: str, reports: Path) -> dict[str, Any]:
    """Run checker ``test`` (``gliderdac`` or ``og``) on ``path`` at every priority; keep the
    JSON report as ``reports/<name>.json``; return {'passed': no high- or medium-priority
    failure and no check that raised (the checker's 'normal' verdict), 'failures':
    [(name, value, messages)] of every failed high-priority result, 'low_failures': those of
    the low priority, 'errors': the checks that raised, 'report': path, 'points': (scored,
    possible)}."""
    CheckSuite.load_all_available_checkers()
    for key in list(CheckSuite.checkers):
        if key.startswith('gliderdac'):
            CheckSuite.checkers[key] = ShippedTablesGliderCheck
    reports.mkdir(parents=True, exist_ok=True)
    report = reports / f'{name}.json'
    skip = [c for (t, c) in OFFLINE if t == test == 'og']
    _, errors = ComplianceChecker.run_checker(str(path), [test], 0, 'strict',
                                              skip_checks=skip, output_filename=str(report),
                                              output_format='json')
    doc = json.loads(report.read_text())

    def failed(priority: str) -> list[tuple[str, list[int], list[str]]]:
        return [(r['name'], r['value'], r['msgs']) for res in doc.values()
                for r in res.get(priority, []) if r['value'][0] != r['value'][1]]

    raised: list[str] = []
    if errors:  # which checks raised (the report does not say)
        suite = CheckSuite()
        groups = suite.run_all(suite.load_dataset(str(path)), [test], None, skip)
        raised = sorted(name.rsplit('.', 1)[-1] for name in groups[test][1])
    failures = failed('high_priorities')
    return {'passed': not failures and not failed('medium_priorities') and not errors,
            'failures': failures, 'low_failures': failed('low_priorities'),
            'errors': raised, 'report': report, 'doc': doc,
            'points': (doc[test]['scored_points'], doc[test]['possible_points'])}
