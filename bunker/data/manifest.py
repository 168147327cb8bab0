"""The raw-data manifest, re-exported from :mod:`bunker.manifest` (its home since the runners check
the checksums on use: importing :mod:`bunker.data` loads every reader, which a run does not need)."""

from bunker.manifest import (
    OPTIONAL,
    REQUIRED,
    ManifestEntry,
    load_measurement_manifest,
    sha256_of,
    verify_manifest_entry,
)

__all__ = [
    "OPTIONAL",
    "REQUIRED",
    "ManifestEntry",
    "load_measurement_manifest",
    "sha256_of",
    "verify_manifest_entry",
]
