"""The shell that the nodes and the offline tools share.

Messages in and out of the core, bags, parameters, topic names and files.
"""
