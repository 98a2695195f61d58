"""Recording storage: SQLAlchemy models, migrations, conversions and queries.

``open_database(url)`` gives a migrated engine; ``gcs.recorder.Recorder`` writes into it.
"""

from gcs.storage.db import DEFAULT_DB, StorageError, open_database, resolve_url
from gcs.storage.models import Base
from gcs.storage.models_vehicle import SurveyRow, VehicleMessageRow

__all__ = [
    "DEFAULT_DB",
    "Base",
    "StorageError",
    "SurveyRow",
    "VehicleMessageRow",
    "open_database",
    "resolve_url",
]
