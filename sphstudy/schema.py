"""JSON Schemas of the spec files, for editors and for checking that schemas/ is current.

Each schema file name maps to the model it is generated from; a new spec kind
(the study spec, say) is one more entry in `SCHEMA_MODELS`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from .fit.spec import FitSpec
from .io.atomic import write_text
from .spec import RunSpec
from .study.spec import StudySpec

__all__ = ["SCHEMA_MODELS", "render_schemas", "schemas", "write_schemas"]

#: Schema file name -> the model it describes.
SCHEMA_MODELS: dict[str, type[BaseModel]] = {
    "run_spec.schema.json": RunSpec,
    "study_spec.schema.json": StudySpec,
    "fit_spec.schema.json": FitSpec,
}


def schemas() -> dict[str, dict[str, Any]]:
    """Schema file name -> JSON Schema (as a dict) of each spec model."""
    return {name: model.model_json_schema() for name, model in SCHEMA_MODELS.items()}


def render_schemas() -> dict[str, str]:
    """Schema file name -> the exact text `write_schemas` writes (indent 2, sorted keys, newline)."""
    return {
        name: json.dumps(schema, indent=2, sort_keys=True) + "\n"
        for name, schema in schemas().items()
    }


def write_schemas(directory: str | Path) -> list[Path]:
    """Write every schema into `directory` (created if missing); return the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_schemas().items():
        path = directory / name
        write_text(path, text)
        written.append(path)
    return written
