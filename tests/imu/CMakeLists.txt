# IIO decoder tests.
