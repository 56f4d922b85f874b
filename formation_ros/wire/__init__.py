"""The wire: message types <-> the core's values (messages), the raw CDR codecs (cdr), the
topic names (topics) and their QoS (qos). Below the nodes and the bag tools, which both
read and write it; it starts no node."""
