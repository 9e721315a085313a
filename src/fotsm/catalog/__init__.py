"""Everything known by name: controller kinds, built-in plants, references, the paper's cases."""
