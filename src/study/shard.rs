//! Deterministic shards of a study (`rollgen study --shard K/N`) and their merge
//! (`rollgen study-merge`): a shard writes its cases' results and a manifest with the study's
//! fingerprint; the merge checks the manifests and writes the outputs of the whole study.
