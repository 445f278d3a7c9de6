# Evaluator and CRLB tests.
