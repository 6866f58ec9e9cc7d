"""Parameter studies: the study spec, its expansion into cases, their execution and the
collected dataset."""

from .executors import run_study
from .expand import (MAX_CASES, Case, Study, TooManyCases, case_key, count_cases, expand_study,
                     load_study, parse_study)
from .spec import StudySpec
from .store import CaseStore

__all__ = ["MAX_CASES", "Case", "CaseStore", "Study", "StudySpec", "TooManyCases", "case_key",
           "count_cases", "expand_study", "load_study", "parse_study", "run_study"]
