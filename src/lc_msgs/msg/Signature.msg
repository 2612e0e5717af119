# A V2X signature (IEEE 1609.2's header fields and an ECDSA P-256 signature; lc_ros.v2x_auth).
# It covers the three fields below and the message's other fields (lc_ros.signed_messages; a
# TrafficState: its CDR bytes before this field, lc_ros.state_cdr).
string signer          # the signing node's certificate name; empty: unsigned
int64 generation_ns    # the signer's clock when it signed (ns; sim time on a simulated graph)
uint64 sequence        # per signer, rising by one per message
uint8[] signature      # DER-encoded ECDSA (r, s); empty: unsigned
