# SPDX-License-Identifier: Apache-2.0
# The hub on a shared lab network: TLS only, mutual authentication, and an access-control list that
# lets only certificate holders of the lab CA publish or subscribe under coloco/** (and the roles'
# grants, coloco/<run>/@clock/**).
# Keys checked against eclipse-zenoh 1.10.2 (the version coloco installs) by tests/test_isolation.py.
# The certificate and key files are the lab's: coloco ships none and never generates them.

listen:
  endpoints: ["tls/10.0.0.5:7447"]
transport:
  link:
    protocols: ["tls"]              # accept no other link protocol (no plain tcp, udp, quic, ws)
    tls:
      root_ca_certificate: /etc/coloco/tls/lab-ca.pem  # clients' certificates must chain to this CA
      listen_certificate: /etc/coloco/tls/hub.pem      # the hub's certificate (SAN: 10.0.0.5)
      listen_private_key: /etc/coloco/tls/hub.key      # keep it on the hub host, readable by its user only
      enable_mtls: true                                # every client must present a certificate too
access_control:
  enabled: true
  default_permission: deny          # anything not allowed below is dropped at the hub
  rules:
    - id: coloco-traffic
      permission: allow
      flows: [ingress, egress]
      messages: [put, declare_subscriber, liveliness_token, declare_liveliness_subscriber, liveliness_query]
      key_exprs: ["coloco/**", "coloco/*/@clock/**"]  # "**" never matches a verbatim chunk: the grants need their own
  subjects:
    - id: lab-roles
      cert_common_names: ["coloco-role"]  # the CN the lab CA puts in the role hosts' certificates
  policies:
    - id: roles-may-run
      rules: [coloco-traffic]
      subjects: [lab-roles]
