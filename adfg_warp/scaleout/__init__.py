"""Scale-out: ``synth`` and ``validate`` work units as Ray tasks; the driver alone writes the dataset."""
