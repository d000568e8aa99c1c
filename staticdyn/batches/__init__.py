"""Many trials on ``dask.distributed`` (``staticdyn batch``, :func:`staticdyn.batch`): a CSV
manifest (:mod:`.manifest`), a trial run on a worker (:mod:`.trial`), the batch itself
(:mod:`.run`), its command line (:mod:`.command`). Dask is imported only when a batch runs."""
