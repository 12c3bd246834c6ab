"""What the stages write and read back: the records, the one reader of the pipeline's
outputs, and the aggregates over seeds that the figures and the report share."""
