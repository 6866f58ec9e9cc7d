"""Parameter studies: the study spec, its expansion into cases, their execution and the
collected dataset."""

from ..lazy import exports

__all__ = ["MAX_CASES", "Case", "CaseStore", "Study", "StudySpec", "TooManyCases", "case_key",
           "count_cases", "expand_study", "load_study", "parse_study", "run_study"]
__getattr__, __dir__ = exports(__name__, {
    "run_study": ".executors", "StudySpec": ".spec", "CaseStore": ".store",
    **dict.fromkeys(["MAX_CASES", "Case", "Study", "TooManyCases", "case_key", "count_cases",
                     "expand_study", "load_study", "parse_study"], ".expand")})
