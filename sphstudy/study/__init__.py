"""Parameter studies: the study spec, its expansion into cases, their execution and the
collected dataset."""

from .executors import run_study
from .expand import Case, Study, case_key, expand_study, load_study, parse_study
from .spec import StudySpec
from .store import CaseStore

__all__ = ["Case", "CaseStore", "Study", "StudySpec", "case_key", "expand_study", "load_study",
           "parse_study", "run_study"]
