"""The shipped demos: what each one runs (a graph, a domain, stages) and where it writes."""
