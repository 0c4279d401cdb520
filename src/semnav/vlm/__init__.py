"""The VLM client that frontier scorers (:mod:`semnav.scoring`) and verifiers (:mod:`semnav.perception`) share.

Modules, lowest first:

* :mod:`~semnav.vlm.redact`: credentials out of URLs before they are logged, shown or stored;
* :mod:`~semnav.vlm.usage`: usage counters (calls, requests, retries, tokens, failures);
* :mod:`~semnav.vlm.prompt`, :mod:`~semnav.vlm.parse`: the prompts and the parsing of answers;
* :mod:`~semnav.vlm.image`: a frame as the JPEG a remote model receives;
* :mod:`~semnav.vlm.cache`: the SQLite answer cache;
* :mod:`~semnav.vlm.retry`: the retry policy and the injectable clock its waits go through;
* :mod:`~semnav.vlm.http`: the instrumented HTTP client, quiet HTTP loggers;
* :mod:`~semnav.vlm.client`: :class:`~semnav.vlm.client.VLMClient` and its config.

This package imports only the core modules (errors, datatypes, categories), never a scorer, an agent
or the evaluation (``tests/unit/test_layering.py``). Importing it imports no optional dependency.
"""
