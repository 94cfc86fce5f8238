"""The mapping module (paper Sec. IV-A): a global top-down semantic map built from depth and
semantic labels, its RGB encoding, egocentric crops, instance bookkeeping, and frontiers."""
