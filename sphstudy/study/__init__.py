"""Parameter studies: the study spec, its expansion into cases, their execution and the
collected dataset."""

from .executors import run_study, running_cases
from .expand import Case, Study, case_key, expand_study, load_study, parse_study
from .spec import StudySpec

__all__ = ["Case", "Study", "StudySpec", "case_key", "expand_study", "load_study",
           "parse_study", "run_study", "running_cases"]
