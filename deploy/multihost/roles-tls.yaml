# SPDX-License-Identifier: Apache-2.0
# The role sessions for hub-tls-acl.yaml: TLS to the hub, verifying its certificate against the lab
# CA and presenting their own (CN=coloco-role) for mutual authentication and the hub's ACL.

connect:
  endpoints: ["tls/10.0.0.5:7447"]
transport:
  link:
    protocols: ["tls"]
    tls:
      root_ca_certificate: /etc/coloco/tls/lab-ca.pem    # trust only the lab CA for the hub's certificate
      connect_certificate: /etc/coloco/tls/role.pem      # this host's certificate, CN=coloco-role
      connect_private_key: /etc/coloco/tls/role.key      # keep it on this host, readable by its user only
      verify_name_on_connect: true                       # the hub's certificate must name 10.0.0.5
